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
