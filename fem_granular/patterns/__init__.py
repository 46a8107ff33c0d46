"""Patterns of the perturbations (paper sections 5 and 6): eigenvector fields on a 2D (X, Y)
mesh and top views of superposed modes (`fields`), and their off-screen images (`rendering`:
pyvista renders, matplotlib lays out)."""

from fem_granular.patterns.fields import (DEFAULT_NX, DEFAULT_NY, DEFAULT_RADIUS_WAVELENGTHS,
                                          FIELDS, LABELS, LAYER_MODE_WIDTH, PATTERNS,
                                          SurfacePattern, VerticalPattern, check_field,
                                          check_pattern, cores_text, leading_with_vector,
                                          panel_table, panel_title, pattern_width,
                                          profile_cores, profiles_rows, require_vtx,
                                          rotation_asymmetry, surface_field, surface_pattern,
                                          vertical_panels, vertical_pattern, write_vtx,
                                          write_xdmf)
from fem_granular.patterns.rendering import (colormap, directions_panel, field_image,
                                             have_renderer, pattern_grid, render_surface,
                                             render_vertical, renderer_missing_reason,
                                             surface_range)

__all__ = [
    "DEFAULT_NX", "DEFAULT_NY", "DEFAULT_RADIUS_WAVELENGTHS", "FIELDS", "LABELS",
    "LAYER_MODE_WIDTH", "PATTERNS", "SurfacePattern",
    "VerticalPattern", "check_field", "check_pattern", "colormap", "cores_text",
    "directions_panel", "field_image", "have_renderer", "leading_with_vector", "panel_table",
    "panel_title", "pattern_grid", "pattern_width", "profile_cores", "profiles_rows",
    "render_surface", "render_vertical", "renderer_missing_reason", "require_vtx",
    "rotation_asymmetry", "surface_field", "surface_pattern", "surface_range",
    "vertical_panels", "vertical_pattern", "write_vtx", "write_xdmf",
]
