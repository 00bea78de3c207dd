"""Run your own controller against the resonant EHA plant over iceoryx2 shared memory.

>>> import resonant_eha
>>> resonant_eha.serve(lambda s: 1.0)   # a constant 1 N·m, until SIGINT/SIGTERM

See :func:`serve` for the protocol it keeps and the summary it writes.
"""

from .params import Parameter
from .sample import Channels, Command, CommandFlags, SensorFlags, SensorSample, layout
from .serve import serve

__version__ = "0.1.0"
__all__ = ["Channels", "Command", "CommandFlags", "Parameter", "SensorFlags", "SensorSample", "layout", "serve"]
