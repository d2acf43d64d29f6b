"""What the test scripts of this folder share: their result file and their usage errors."""

import argparse
import json
import os
import sys

# The exit code every script here gives a usage error (each script's table has it).
EXIT_ERROR = 4


def write_result(path, result):
    """Atomically, so that a reader never sees half a file."""
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


class ArgumentParser(argparse.ArgumentParser):
    """Usage errors exit EXIT_ERROR, not argparse's 2 (which means timeout here), naming the
    script."""

    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"{self.prog}: {message}", file=sys.stderr)
        sys.exit(EXIT_ERROR)
