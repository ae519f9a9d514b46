"""The exceptions lamina raises (defined in the Rust core's binding crate).

``LaminaError`` is the base of ``ParseError`` (a file does not follow its format; the
message names file and line), ``ConfigError`` (a TOML file or option) and
``InvalidInputError`` (a value out of its domain). Missing files raise
``FileNotFoundError``, other operating-system failures ``OSError``.
"""

from ._lamina import ConfigError, InvalidInputError, LaminaError, ParseError

__all__ = ["LaminaError", "ParseError", "ConfigError", "InvalidInputError"]
