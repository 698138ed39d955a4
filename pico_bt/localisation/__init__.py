"""The pose: an EKF (filterpy) fusing odometry with corner and wall-line landmarks."""
