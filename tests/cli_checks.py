"""Checks shared by the CLI tests (imported as a top-level module: tests/ is on sys.path)."""


def one_line_error(res, *fragments):
    """``res`` (a click CliRunner result) is a usage/input error: exit 2, exactly one stderr
    line starting ``error: `` that contains every fragment."""
    assert res.exit_code == 2, res.output
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), res.stderr
    for f in fragments:
        assert f in err[0], err[0]
