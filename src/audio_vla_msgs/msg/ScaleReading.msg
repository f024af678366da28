# One food-scale reading, converted to grams.
std_msgs/Header header
float64 grams
# True when the scale reports a settled (stable) weight.
bool stable
# Unit the scale itself reported (g, kg, oz), kept for traceability.
string raw_unit
