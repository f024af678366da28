# The paper's recipe: Llama-2-7B, DINOv2 + SigLIP, AudioCLIP's audio head, LoRA rank 32,
# global batch 8, lr 1e-4 with a cosine decay, 50k steps, on two GPUs:
#   torchrun --nproc_per_node 2 -m audio_vla_core.cli.main train configs/train/paper.yaml
# Ablations: --set ablation=vision_only (no audio tokens) or ablation=no_audio_lora.
# The pretrained paths are local directories (files for the audio head); nothing downloads.
preset: paper
data: [bags]
out: runs/paper
steps: 50000
batch_size: 8
lr: 1.0e-4
min_lr: 0.0
warmup_steps: 0
lora_rank: 32
ablation: none
val_fraction: 0.1
val_every: 1000
val_samples: 400
save_every: 5000
log_every: 10
augment: true
num_workers: 4
device: auto
seed: 0
index_cache: ~/.cache/audio-vla/index
pretrained:
  llm: models/llama-2-7b-hf
  dinov2: models/dinov2-large
  siglip: models/siglip-so400m-patch14-224
  audio: models/audioclip/AudioCLIP-Full-Training.pt
