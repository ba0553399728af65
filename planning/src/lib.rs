//! Generic sampling-based motion planning over joint spaces: interpolation, RRT, bidirectional RRT, RRT-Connect, potential fields, smoothing and time parameterisation
