"""Camera sources (V4L2 devices, video files, image folders) behind one interface."""
