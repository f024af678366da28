"""audio_vla_sim: the simulated workcell of the Audio-VLA suite.

A MuJoCo model of the AgileX Piper (built from the same DH table and joint limits the driver
uses) on a table with a whiteboard and an eraser (task EAWM) and a bowl of oat-like particles, a
measuring spoon and a scale (task S5GO). The arm is driven over piper-sim's CAN emulation, so the
real ``piper_driver_node`` runs unchanged; cameras are rendered offscreen; contacts become
contact-microphone audio through a sound library.

Importing the package picks an offscreen OpenGL backend for MuJoCo when ``MUJOCO_GL`` is unset
(EGL where a GPU is visible, else OSMesa); MuJoCo reads it when it is first imported.
"""

from audio_vla_sim.gl import select_default_backend

select_default_backend()
