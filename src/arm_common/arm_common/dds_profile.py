"""The Fast DDS participant profile every process of ours uses: a participant re-announces itself every
0.5 s instead of Fast DDS's 3 s.

Why (measured here, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST): a participant that starts later is heard by an
older one at once, but it learns of the older one only at the older one's next periodic announcement. An
`arm watch` started 3 s before a 0.3 s run missed it entirely in 8 trials of 18 (the run's processes had come
and gone between two announcements) and saw all of 10 with 0.5 s. The same wait held back a run's
start whenever a node came up after the recorder. The cost is a few hundred small UDP datagrams a second
on loopback.

`use_fast_announcements()` points FASTRTPS_DEFAULT_PROFILES_FILE at this profile before rclpy starts, unless
the user has chosen a profile of their own (then theirs applies, as Fast DDS reads only one).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

ANNOUNCEMENT_PERIOD_NS = 500_000_000
ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
USER_ENVS = (ENV, "FASTDDS_DEFAULT_PROFILES_FILE")
PROFILE = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="arm_stack_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>{ANNOUNCEMENT_PERIOD_NS}</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""


def profile_path() -> Path:
    """The profile on disk (written once per machine and content: the name carries the period)."""
    path = Path(tempfile.gettempdir()) / f"arm_stack_fastdds_announce_{ANNOUNCEMENT_PERIOD_NS}ns.xml"
    if not path.is_file() or path.read_text() != PROFILE:
        partial = path.with_name(f"{path.name}.{os.getpid()}")
        partial.write_text(PROFILE)
        partial.replace(path)   # atomic: a process starting beside us never reads half a file
    return path


def use_fast_announcements(environ=os.environ) -> None:
    """Make the participants this process (or a child given `environ`) creates use the profile."""
    if not any(environ.get(name) for name in USER_ENVS):
        environ[ENV] = str(profile_path())
