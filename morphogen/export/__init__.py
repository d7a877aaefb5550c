"""Exports of a built robot: URDF (yourdfpy), rest-pose mesh (trimesh), PNG thumbnail."""
