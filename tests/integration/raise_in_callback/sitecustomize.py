"""Put on PYTHONPATH by test_composed_failure.py only: every Python process of that run imports it at start.

With ARM_TEST_RAISE_AT_NS set, flex1's controller raises in its callback once it answers the state of that
stamp [ns]: a node that fails inside a composed container while its neighbours run on."""
import os

if os.environ.get("ARM_TEST_RAISE_AT_NS"):
    from arm_flex1 import controller_node

    _at_ns = int(os.environ["ARM_TEST_RAISE_AT_NS"])
    _respond = controller_node.Flex1ControllerNode.respond

    def respond(self, stamp, inputs):
        if stamp >= _at_ns:
            raise ZeroDivisionError(f"injected by the test at stamp {stamp} ns")
        return _respond(self, stamp, inputs)

    controller_node.Flex1ControllerNode.respond = respond
