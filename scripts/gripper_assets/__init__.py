"""Building blocks of ``scripts/build_gripper_assets.py`` (the bundled Franka Panda hand assets).

* :mod:`.config`: sources, frame axes and build settings;
* :mod:`.mjcf`: ``hand.xml`` parsed into geoms and joints in the hand body frame;
* :mod:`.geometry`: meshes, convex hulls and their planes;
* :mod:`.collision`: the solid parts (one hull per body or per MuJoCo collision geom);
* :mod:`.inner_surface`: the inner-surface point cloud (finger pads and palm);
* :mod:`.visual`: decimated visual meshes;
* :mod:`.description`: the ``steingrasp.gripper/1`` dictionary;
* :mod:`.writing`: ``gripper.json``, ``SOURCE.md`` and the copied sources;
* :mod:`.checks`: invariants, the sanity plot and the printed summary.
"""
