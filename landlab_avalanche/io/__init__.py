"""Reading terrain and releases, recording runs and writing results for GIS and xarray users."""
from .checkpoint import read_checkpoint, write_checkpoint
from .recorder import Recorder

__all__ = ["Recorder", "read_checkpoint", "write_checkpoint"]
