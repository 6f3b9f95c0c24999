"""Numba's on-disk kernel cache, keyed by the whole package's source.

numba reuses a cached kernel as long as the source file of the kernel itself is unchanged: a
change in a function it calls or inlines from another file, or in a module constant it reads as a
global, is not seen (numba issue #1833, open since 2016; numba's docs, "Notes on caching": "Cache
invalidation fails to recognize changes in symbols defined in a different file"). gadgetpy's
kernels do both (the cooling kernels inline sph/thermal.py's, the walks read gravity constants), so
after an edit or a `git pull` that touches only the callee, numba would load the old machine code
and the run would compute with it, silently.

So gadgetpy keeps its kernels in a directory named by a hash of every ``.py`` file of the package,
``gadgetpy-<hash>``: a change anywhere in the package compiles afresh into a new directory, and a
kernel of other sources is never loaded. The directory sits in ``gadgetpy/__pycache__`` (older
ones there are removed), or under ``$NUMBA_CACHE_DIR`` when that is set, or under
``$XDG_CACHE_HOME/gadgetpy`` (``~/.cache/gadgetpy``) when the package folder is not writable.

``configure()`` runs when the package is imported, before any kernel is defined (numba picks a
kernel's cache directory when its decorator runs). It sets ``NUMBA_CACHE_DIR`` in the environment,
so that MPI ranks and other child processes of the same sources use the same directory, or
numba's config directly if numba is already imported. Hashing the sources takes a few ms.
"""
import hashlib
import os
import shutil
import sys

PREFIX = "gadgetpy-"
PACKAGE = os.path.dirname(os.path.abspath(__file__))


def source_hash(package=PACKAGE):
    """SHA-1 (first 16 hex digits) of the relative paths and contents of the package's .py files."""
    h = hashlib.sha1()
    for root, dirs, files in os.walk(package):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(root, name)
                h.update(os.path.relpath(path, package).encode())
                with open(path, "rb") as f:
                    h.update(hashlib.sha1(f.read()).digest())
    return h.hexdigest()[:16]


def _writable(folder):
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def cache_root(environ=os.environ, package=PACKAGE):
    """(folder that holds the gadgetpy-<hash> directories, whether it is the package's own)."""
    given = environ.get("NUMBA_CACHE_DIR")
    if given:  # the user's choice, or the directory a parent process of some gadgetpy chose
        given = os.path.abspath(given)
        return (os.path.dirname(given) if os.path.basename(given).startswith(PREFIX) else given), False
    own = os.path.join(package, "__pycache__")
    if _writable(own):
        return own, True
    xdg = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(xdg, "gadgetpy"), False


def configure(environ=os.environ, package=PACKAGE):
    """Point numba's cache at this source's directory; return it."""
    root, own = cache_root(environ, package)
    target = os.path.join(root, PREFIX + source_hash(package))
    if own:  # earlier sources' kernels in the package's own __pycache__ can never be loaded again
        try:
            stale = [d for d in os.listdir(root) if d.startswith(PREFIX) and d != os.path.basename(target)]
        except OSError:
            stale = []
        for d in stale:
            shutil.rmtree(os.path.join(root, d), ignore_errors=True)
    environ["NUMBA_CACHE_DIR"] = target
    numba = sys.modules.get("numba")
    if numba is not None:  # imported before gadgetpy: its config has read the environment already
        numba.config.CACHE_DIR = target
    return target


def directory():
    """The cache directory of this process (after configure())."""
    return os.environ.get("NUMBA_CACHE_DIR", "")
