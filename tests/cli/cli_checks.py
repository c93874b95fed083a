"""Checks shared by the CLI tests."""


def assert_bad_input(res, *needles: str):
    """Exit status 2, nothing on stdout, no traceback, and every needle in the message."""
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr + res.stdout
    assert res.stdout == ""
    for needle in needles:
        assert needle in res.stderr, (needle, res.stderr)
