"""Physics on ray results: radio (ITU-R P.2040 materials, Friis, knife-edge diffraction),
and later illumination and heat. Imports only :mod:`raytrace` from this project."""
