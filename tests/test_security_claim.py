"""README 'Security notes' says the Fast DDS of our ROS wheels is built without DDS-Security, so SROS2 cannot be
enforced here. That is checked, not assumed: the library has none of the security plugins' names and carries
Fast DDS's 'security is disabled' message. If a wheel update brings DDS-Security, this fails and the README's
note (and the command path's design, docs/decisions.md) must be revisited."""
import glob
import os
import sys


def test_the_wheels_fast_dds_has_no_dds_security():
    libs = sorted(glob.glob(os.path.join(sys.prefix, "lib*", "libfastrtps.so.*.*.*")))
    assert libs, f"no libfastrtps.so under {sys.prefix}"
    data = open(libs[0], "rb").read()
    assert b"security is disabled" in data
    for plugin in (b"PKI-DH", b"builtin.Access-Permissions", b"dds.sec.auth.plugin"):
        assert plugin not in data, f"{libs[0]} now has {plugin!r}: DDS-Security may be available -- update the README"
