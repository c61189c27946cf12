about: >-
  Grippers that pinch a lace, not only hook it (issue 27; docs/scene-model.md, "Grasping a lace"). The built-in
  fingers squeeze with up to 40 N each, so a closed pinch alone presses the lace with about 80 N (PyBullet reads
  80 to 99 N while it carries the lace), next to the 100 N bound lacectl holds its runs to; 10 N a finger still
  holds the lace through a carry (friction 1.0: about 20 N of grip against the lace's 0.4 kg) at about a quarter
  of the force. Everything else is the built-in scene.
controller:
  finger_force_limit: 10.0
