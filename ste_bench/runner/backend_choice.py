"""Which backend runs the episodes: ``make_backend("local" | "ray", workers)``.

Its own module so that neither backend imports the other: ``backends`` (the interface and the local
process pool) and ``ray_backend`` (built on that interface) sit below this choice, and Ray is imported
only when asked for.
"""

from __future__ import annotations

from .backends import Backend, LocalPool

#: The backend names ``--backend`` accepts.
BACKENDS = ("local", "ray")


def make_backend(name: str, workers: int) -> Backend:
    """``"local"`` -> ``LocalPool(workers)``; ``"ray"`` -> ``ray_backend.RayBackend(workers)`` (which
    starts or joins Ray on first use).

    Raises:
        ValueError: an unknown name, or ``ray`` without the ``ray`` extra installed.
    """
    if name == "local":
        return LocalPool(workers)
    if name == "ray":
        try:
            import ray  # noqa: F401
        except ModuleNotFoundError:
            raise ValueError("--backend ray needs the ray extra: pip install -e '.[ray]' (or pip install "
                             "'ste-bench[ray]'); the default --backend local needs nothing") from None
        from .ray_backend import RayBackend

        return RayBackend(workers)
    raise ValueError(f"unknown backend {name!r}: choose one of {', '.join(BACKENDS)}")
