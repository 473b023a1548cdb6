"""Control laws for any arm, designed from its model (`protocol.ArmModel`): PD with gravity compensation
(`pd_gravity`), computed torque (`computed_torque`), LQR with integral action and gravity feedforward (`lqr`);
design weights by documented rules (`weights`). Plain numpy and scipy: no ROS, and no import of a model's
package (the model is passed in)."""
