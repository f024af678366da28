# The tiny preset on the CPU: a smoke run of the whole training path from recorded bags.
#   audio-vla train configs/train/tiny.yaml --data 'bags/pick/**'
preset: tiny
data: [bags]
out: runs/tiny
steps: 300
batch_size: 8
lr: 1.0e-3
warmup_steps: 10
val_fraction: 0.1
val_every: 50
save_every: 100
log_every: 10
augment: true
num_workers: 2
device: cpu
seed: 0
