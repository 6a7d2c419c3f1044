"""The sample demonstrations, shipped inside the built distribution as the package ``app.static``
(see ``[tool.setuptools.package-dir]`` in pyproject.toml and ``app.resources``)."""
