"""The identifiable parameters by name (no torch: a command line's parser reads them)."""

#: every identifiable parameter, by name
PARAMETERS = ("d_lin_u", "d_lin_v", "d_lin_r", "d_quad_u", "d_quad_v", "d_quad_r", "gain_left", "gain_right",
              "cog_x", "cog_y", "mass", "izz", "rev_left", "rev_right")  # fmt: skip
#: what :func:`identify` fits unless told otherwise
DEFAULT_FIT = ("d_lin_u", "d_lin_v", "d_lin_r", "d_quad_u", "d_quad_v", "d_quad_r", "gain_left", "gain_right", "cog_y")
