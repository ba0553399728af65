//! Inverse kinematics for serial chains: velocity and null-space IK, damped least squares, restarts and a closed-form Panda solver
