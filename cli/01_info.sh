#!/usr/bin/env bash
# What is installed: hitgeom's version, its dependencies, numba's threading layer, bundled data.
set -euo pipefail
hitgeom --version
hitgeom info
