"""The command-line arguments of the gallery's examples when the documentation runs them."""


def reset_argv(gallery_conf, script_vars) -> list[str]:
    """``--quick`` for the identification example (a shorter excitation), none otherwise."""
    return ["--quick"] if script_vars["src_file"].endswith("identify_puma.py") else []
