"""The robot stage: a robot interface (``base``), its safety envelope, a perturbed simulated reality
seen only through its camera (``sim_real``), a UR5e + RealSense backend (``ur5e``), perception from
RGB-D frames to estimated object poses (``perception``), and the episode adapter that plans on those
estimates (``scene``)."""
