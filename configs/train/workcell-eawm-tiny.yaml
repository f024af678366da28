# The checkpoint shipped in checkpoints/workcell-eawm-tiny for the `workcell-policy` profile: tiny
# preset learnt from scratch (backbone trained, not frozen under LoRA: its weights are random)
# on MuJoCo workcell recordings (EAWM, the scripted expert as leader); docs/policy.md:
#   audio-vla train configs/train/workcell-eawm-tiny.yaml
preset: tiny
data: [bags/EAWM]
out: runs/workcell-eawm-tiny
steps: 1500
batch_size: 8
lr: 1.0e-3
min_lr: 1.0e-5
warmup_steps: 20
train_backbone: true
val_fraction: 0.15
val_every: 250
val_samples: 200
save_every: 500
log_every: 10
augment: false
num_workers: 2
device: cpu
seed: 0
