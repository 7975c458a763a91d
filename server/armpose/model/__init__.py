"""The biomechanical arm model: DH table, model file, URDF, Pinocchio kinematics."""
