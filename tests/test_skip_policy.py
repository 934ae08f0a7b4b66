"""The skip policy of tests/conftest.py: a skip outside ALLOWED_SKIPS fails the session.

Each test runs a small pytest session (pytester) under a copy of the suite's own conftest.py, so
what is tested is the hook CI runs, not a re-implementation of it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

CONFTEST = Path(__file__).with_name("conftest.py")


@pytest.fixture
def session(pytester):
    """A pytester folder with the suite's conftest.py and its ``slow`` marker."""
    pytester.makeconftest(CONFTEST.read_text())
    pytester.makeini("[pytest]\nmarkers =\n    slow: long-running\n")
    return pytester


def test_an_unexpected_skip_fails_the_session(session):
    session.makepyfile(
        """
        import pytest

        def test_runs():
            pass

        def test_skips():
            pytest.skip("the optional thing is missing")
        """
    )
    result = session.runpytest()
    result.assert_outcomes(passed=1, failed=1)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*unexpected skip of *test_skips*the optional thing is missing*"])


def test_a_skipif_mark_and_a_skip_in_a_fixture_fail_too(session):
    session.makepyfile(
        """
        import pytest

        @pytest.fixture
        def needs_a_tool():
            pytest.skip("tool not installed")

        @pytest.mark.skipif(True, reason="no bundled model")
        def test_marked():
            pass

        def test_fixture(needs_a_tool):
            pass
        """
    )
    result = session.runpytest()
    result.assert_outcomes(errors=2)  # skips in setup become setup errors
    assert result.ret == pytest.ExitCode.TESTS_FAILED


def test_a_module_skipped_at_import_fails_the_session(session):
    # What a module-level pytest.importorskip of a missing dependency does.
    session.makepyfile(
        """
        import pytest

        pytest.importorskip("steingrasp_no_such_module")

        def test_never_collected():
            pass
        """
    )
    result = session.runpytest()
    assert result.ret != pytest.ExitCode.OK
    result.stdout.fnmatch_lines(["*unexpected skip of *steingrasp_no_such_module*"])


def test_allowed_skips_and_deselected_tests_pass(session):
    session.makepyfile(
        """
        import pytest

        def test_render():
            pytest.skip("no offscreen OpenGL (MUJOCO_GL=egl): EGL not found")

        @pytest.mark.slow
        def test_long():
            pytest.skip("would fail the session if it ran")

        @pytest.mark.xfail(reason="a known bug", strict=True)
        def test_known_bug():
            assert False
        """
    )
    result = session.runpytest("-m", "not slow")
    result.assert_outcomes(skipped=1, xfailed=1, deselected=1)
    assert result.ret == pytest.ExitCode.OK


def test_the_allow_list_matches_a_node_id_or_a_reason_prefix():
    from conftest import ALLOWED_SKIPS, skip_allowed

    assert all(why for _, why in ALLOWED_SKIPS)  # every entry says why it is allowed
    node = "tests/test_collision_model.py::test_solid_parts_are_the_collision_geoms[franka_panda]"
    assert skip_allowed(node, "anything")
    assert not skip_allowed(node.replace("[franka_panda]", "[franka_panda_geoms]"), "anything")
    assert skip_allowed("tests/test_x.py::test_y", "no offscreen OpenGL (MUJOCO_GL=egl): ...")
    assert not skip_allowed("tests/test_x.py::test_y", "mujoco: could not import")
