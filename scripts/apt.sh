#!/usr/bin/env bash
# `apt_install WHY PACKAGE...`: installs Debian/Ubuntu packages (as root, or
# through sudo), saying why; fails with the package names where there is
# no apt-get. Sourced by the other scripts.

apt_install() {
    local why="$1"
    shift
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "setup: no apt-get here; install $* yourself ($why)" >&2
        return 1
    fi
    echo "setup: installing $* ($why)" >&2
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
