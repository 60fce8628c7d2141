"""Viewing: MeshCat model, server, scene, live view, replay and HTML export."""
