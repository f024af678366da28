# A tiny policy for S5GO in the MuJoCo workcell (not shipped: see docs/sim.md for its closed-loop TCR): tiny
# preset learnt from scratch (backbone trained, not frozen under LoRA: its weights are random)
# on MuJoCo workcell recordings (S5GO, the scripted expert as leader); docs/policy.md:
#   audio-vla train configs/train/workcell-s5go-tiny.yaml
preset: tiny
data: [bags/S5GO]
out: runs/workcell-s5go-tiny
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
