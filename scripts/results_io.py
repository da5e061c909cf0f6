"""What scripts/make_results.py and scripts/plot_results.py share: reading the tools' JSON
with one clear line on failure (the script's name, the file, what it should have been)."""
import json
import os
import sys


def fail(message):
    sys.exit(f"{os.path.splitext(os.path.basename(sys.argv[0]))[0]}: {message}")


def load_json(path, what):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: not a readable {what} ({e})")
