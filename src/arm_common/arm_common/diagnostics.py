"""/diagnostics as the nodes publish it: one status, stamped with the simulated time of its step."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def diagnostic_array(name: str, hardware_id: str, level: bytes, message: str, t_ns: int,
                     values: dict) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    arr.status = [status]
    return arr
