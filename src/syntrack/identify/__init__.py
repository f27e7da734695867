"""Identification of a robot's model from its logs (`syntrack identify`): what eq. 9 lets a
log determine, estimated with its uncertainty, written as a scenario fragment."""
