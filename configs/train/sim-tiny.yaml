# The checkpoint shipped in checkpoints/sim-tiny for the `sim` profile and `make demo`: the tiny
# preset learnt from scratch (backbone trained, not frozen under LoRA: its weights are random)
# on sim-teleop recordings. Regenerate it as docs/policy.md says:
#   audio-vla train configs/train/sim-tiny.yaml --data 'bags/sim_follow/**'
preset: tiny
data: [bags/sim_follow]
out: runs/sim-tiny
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
