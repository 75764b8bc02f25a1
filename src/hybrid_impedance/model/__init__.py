"""The model layer: the robot (URDF → Pinocchio, validation, payload copy), the errors, the
validation and serialisation helpers, and the data that crosses layers."""
