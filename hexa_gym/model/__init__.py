"""The airframe's physics, with no engine: params, kinematics, rigid-body dynamics, rotor and motor, allocation."""
