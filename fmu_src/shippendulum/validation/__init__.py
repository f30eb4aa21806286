"""Independent comparison models for validating the ship–pendulum multibody code.

``grm3d`` is the paper's GRM3D case (all four joints locked: one rigid body on
the moving deck) and ``psm3d`` its PSM3D case (knee, waist and neck locked: one
rigid body on a spherical ankle joint with PD control of the ankle angles).
Both are written from first principles with numpy and scipy only and share no
code with the main model (Bourgeois & Langlois, section 5).
"""
