"""The ``snakegp`` command line: a click group whose commands are thin shells over ``snakebot``."""
