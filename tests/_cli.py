"""The ikgen command line run inside the test process."""

from ikgen import cli


def run(capsys, *argv):
    """``ikgen ARGV...`` (each argument as a string): (exit status, stdout, stderr)."""
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err
