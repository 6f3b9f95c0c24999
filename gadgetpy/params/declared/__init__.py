"""Every parameter declaration, one file per owning module (plain data, no kernels).

Each module of this package is imported (in name order) when the registry is first needed, so a
new module's declarations need no edit here.
"""
import importlib
import pkgutil

for _info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    importlib.import_module(f"{__name__}.{_info.name}")
