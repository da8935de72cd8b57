"""The optional dependencies, each with the extra that installs it: a missing one is a
ModuleNotFoundError that names the pip command."""

import importlib

# module -> the extra of `pip install "usde[...]"` that brings it.
EXTRAS = {"pandas": "pandas", "ray": "ray", "mujoco": "mujoco"}


def require(module: str, what: str):
    """`module`, imported; if it is not installed, a ModuleNotFoundError saying that `what`
    needs it and how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        extra = EXTRAS.get(module, "all")
        raise ModuleNotFoundError(
            f"{what} needs {module}, which is not installed: "
            f'pip install "usde[{extra}]" (or "usde[all]" for every optional dependency)',
            name=module,
        ) from e
