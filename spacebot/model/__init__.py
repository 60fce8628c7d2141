"""The robot model: parameters (Table I and assumed), the appendage (eq. 1-3, beam fitting), the companion
file's schema, the loaded robot, its solar panels, the registry of robots, and the URDF writers.

Reading order, and the import order: ``params`` → ``appendage``, ``beam`` → ``_json_values`` → ``companion`` →
``robot`` → ``panels``, ``registry`` (no yourdfpy: the simulation imports these) → ``urdf``, ``urdf_values``;
``panel_params`` → ``chain_urdf`` → ``chain_mechanics`` → ``multimode`` (the beam's chain of virtual joints);
``orbit_arms`` → ``orbit_params`` → ``orbit_composition`` → ``orbit`` (the servicers); ``collision``, ``meshes``.
The writers and fits use yourdfpy and lxml; only generators, fits and exports import them."""
