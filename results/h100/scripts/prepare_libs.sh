#!/bin/bash
# Run here, once, before a device call: downloads the Debian packages that libs.sh unpacks on the
# GPU machine into .gl (which the call carries; it is not committed).
set -eu
cd "$(dirname "$0")/../../.."
mkdir -p .gl
cd .gl && apt-get download libbenchmark1debian
