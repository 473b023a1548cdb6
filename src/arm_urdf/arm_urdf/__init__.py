"""Arms from URDF files: the description (`description`, with our namespace's `schema`), the model
(`model.UrdfArm`, Pinocchio's rigid body plus motors and series springs), the simulator's plant (`plant`), and
the Panda of example-robot-data (`panda`)."""
