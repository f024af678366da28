# Task Completion Rate: tcr = progress / target, clipped to [0, 1].
std_msgs/Header header
string task
string episode_id
float32 progress
float32 target
float32 tcr
bool success
