# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""The console scripts invdyn_check, invdyn_play and invdyn_record: argparse and main(argv)."""
