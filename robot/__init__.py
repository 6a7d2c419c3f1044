"""The MiniARM description, shipped inside the built distribution as the package ``app.robot``
(see ``[tool.setuptools.package-dir]`` in pyproject.toml and ``app.resources``)."""
