# One block of contact-microphone audio: one 25 Hz control step at 44.1 kHz is 1764 frames.
# header.stamp is the capture time of the first frame (device ADC clock mapped to ROS time).
std_msgs/Header header
uint32 sample_rate
uint16 channels
# Index of the first frame since capture start; a jump between consecutive chunks is a gap.
uint64 first_frame
uint32 frames
# Interleaved samples (frame-major: f0c0, f0c1, f1c0, ...), range [-1, 1].
float32[] data
