"""The Fast DDS profile every process of ours starts with (arm_common.dds_profile), without ROS."""
import xml.etree.ElementTree as ET

from arm_common import dds_profile

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def test_the_profile_is_the_default_participant_profile_with_a_half_second_announcement():
    root = ET.fromstring(dds_profile.profile_path().read_text())
    participant = root.find("f:participant", NS)
    assert participant.get("is_default_profile") == "true"
    period = participant.find("f:rtps/f:builtin/f:discovery_config/f:leaseAnnouncement", NS)
    assert (int(period.find("f:sec", NS).text), int(period.find("f:nanosec", NS).text)) == (0, 500_000_000)


def test_it_is_used_unless_the_user_chose_a_profile_of_their_own():
    env = {}
    dds_profile.use_fast_announcements(env)
    assert env[dds_profile.ENV] == str(dds_profile.profile_path())
    for name in dds_profile.USER_ENVS:
        theirs = {name: "/home/user/my_profile.xml"}
        dds_profile.use_fast_announcements(theirs)
        assert theirs == {name: "/home/user/my_profile.xml"}


def test_the_variables_are_the_ones_fast_dds_reads():
    assert dds_profile.ENV == "FASTRTPS_DEFAULT_PROFILES_FILE"
    assert dds_profile.USER_ENVS == ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
    assert dds_profile.ANNOUNCEMENT_PERIOD_NS == 500_000_000


def test_the_profile_is_written_once_per_machine_and_rewritten_when_its_text_differs(tmp_path, monkeypatch):
    monkeypatch.setattr(dds_profile.tempfile, "gettempdir", lambda: str(tmp_path))
    path = dds_profile.profile_path()
    assert path == tmp_path / "arm_stack_fastdds_announce_500000000ns.xml"   # the name carries the period
    assert path.read_text() == dds_profile.PROFILE and sorted(tmp_path.iterdir()) == [path]
    inode = path.stat().st_ino
    assert dds_profile.profile_path() == path and path.stat().st_ino == inode          # kept as it is
    path.write_text("<profiles/>")                                                     # another's, or stale
    assert dds_profile.profile_path() == path and path.read_text() == dds_profile.PROFILE
    assert sorted(tmp_path.iterdir()) == [path]                                         # no partial file left


def test_an_empty_variable_is_no_choice_of_the_user():
    env = {"FASTDDS_DEFAULT_PROFILES_FILE": ""}
    dds_profile.use_fast_announcements(env)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(dds_profile.profile_path())
