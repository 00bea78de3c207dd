"""The sample types of the bridge as ctypes mirrors, their flags, and their layout.

The layout is the one of ``bridge/src/sample.rs`` (``#[repr(C)]``, little-endian, naturally
aligned, no hidden padding). ``type_name()`` gives iceoryx2 the Rust type name, so a Python
client and the Rust processes open the same services.
"""

import ctypes

u32, u64, f64 = ctypes.c_uint32, ctypes.c_uint64, ctypes.c_double


class SensorFlags:
    """Bits of ``SensorSample.flags``."""

    COMMAND_MISSING = 1 << 0  #: the command for this tick had not arrived: the last one was held
    COMMAND_LATE = 1 << 1  #: a command arrived after its deadline (counted, never applied)
    SAFE_STATE = 1 << 2  #: the plant holds its safe torque (controller absent or silent)
    PEAK_LIMIT = 1 << 3  #: the drive clipped the demand at its peak torque
    CONTINUOUS_LIMIT = 1 << 4  #: the drive folded the demand back to its continuous rating
    RELIEF_OPEN = 1 << 5  #: a cross-line relief valve was open during this tick
    PRESSURE_FLOOR = 1 << 6  #: a line pressure sat on its floor (cavitation)
    COMMAND_REJECTED = 1 << 7  #: a command was refused and not applied
    END_OF_RUN = 1 << 8  #: the plant ended its run; ``seq`` is the number of samples of the run
    HANDSHAKE = 1 << 9  #: the plant waits for a controller: answer with a HANDSHAKE command
    OUT_OF_ENVELOPE = 1 << 10  #: the model left its envelope (a pressure beyond the 200 bar sensors)
    STALLED = 1 << 11  #: the plant stalled before this tick: the skipped ticks were not replayed
    BACKLOG = 1 << 12  #: a replay's backlog: skipped in the recorded run; the next one follows at once
    KNOWN = (1 << 13) - 1  #: every bit above: a sample with another one is refused


class CommandFlags:
    """Bits of ``Command.flags``."""

    INPUT_REJECTED = 1 << 0  #: the sample had a non-finite channel or an unknown flag: the last output was held
    OUTPUT_LIMITED = 1 << 1  #: the controller limited its output
    HANDSHAKE = 1 << 2  #: the answer to a handshake sample (no torque, no place in the sequence)


class Channels(ctypes.Structure):
    """The measured channels of the rig (SI units)."""

    _fields_ = [
        ("load_cell_force_n", f64),
        ("p1_pa", f64),
        ("p2_pa", f64),
        ("resolver_angle_rad", f64),
        ("test_machine_position_m", f64),
        ("cylinder_extension_m", f64),
        ("motor_speed_rad_per_s", f64),
        ("motor_current_a", f64),
    ]

    @classmethod
    def type_name(cls):
        """The Rust type name."""
        return "resonant_eha::Channels::v1"


class SensorSample(ctypes.Structure):
    """One plant tick, plant -> controller (112 bytes, alignment 8)."""

    _fields_ = [
        ("seq", u64),
        ("tick_time_ns", u64),
        ("send_time_ns", u64),
        ("sim_time_s", f64),
        ("channels", Channels),
        ("applied_torque_nm", f64),
        ("flags", u32),
        ("round_trip_ns", u32),
    ]

    @classmethod
    def type_name(cls):
        """The Rust type name, as iceoryx2 must see it."""
        return "resonant_eha::SensorSample::v1"


class Command(ctypes.Structure):
    """The controller's answer to one sample, controller -> plant (48 bytes, alignment 8)."""

    _fields_ = [
        ("answers_seq", u64),
        ("seq", u64),
        ("torque_demand_nm", f64),
        ("receive_time_ns", u64),
        ("send_time_ns", u64),
        ("flags", u32),
        ("reserved", u32),
    ]

    @classmethod
    def type_name(cls):
        """The Rust type name, as iceoryx2 must see it."""
        return "resonant_eha::Command::v1"


def layout():
    """Size, alignment, type name and field offsets of the types, from the ctypes classes.

    Channel offsets are relative to ``Channels``. A Rust test compares this with the Rust layout.
    """
    from .params import ParamReply, ParamRequest

    out = {}
    for cls in (SensorSample, Channels, Command, ParamRequest, ParamReply):
        out[cls.__name__] = {
            "size": ctypes.sizeof(cls),
            "align": ctypes.alignment(cls),
            "type_name": cls.type_name(),
            "offsets": {name: getattr(cls, name).offset for name, _ in cls._fields_},
        }
    return out
