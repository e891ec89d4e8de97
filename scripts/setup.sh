# Sourced by ./editor and ./test: make sure the system packages and the project's .venv
# are there (installing what is missing), then leave $SEAM_PY pointing at its Python.
set -euo pipefail
SEAM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# System packages: Mesa's OpenGL and the X11 libraries GLFW loads; Xvfb for the tests.
seam_apt() {
    local missing=()
    for p in "$@"; do
        dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    command -v apt-get >/dev/null || { echo "seam: please install: ${missing[*]}" >&2; return 0; }
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "seam: installing ${missing[*]}" >&2
    $sudo apt-get update -qq >/dev/null && \
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
}
SEAM_GL_PACKAGES=(libgl1 libegl1 libgl1-mesa-dri libglx-mesa0 libx11-6 libxrandr2 libxinerama1
                  libxcursor1 libxi6 libxxf86vm1 libxkbcommon0)

seam_python() {
    for py in python3.11 python3.12 python3.13 python3; do
        if command -v "$py" >/dev/null && "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
            echo "$py"; return 0
        fi
    done
    echo "seam: Python 3.11 or newer is needed" >&2; return 1
}

seam_venv() {
    local venv="$SEAM_ROOT/.venv" py
    py="$(seam_python)"
    if [ ! -x "$venv/bin/python" ]; then
        if ! "$py" -m venv "$venv" 2>/dev/null; then
            rm -rf "$venv"
            seam_apt "$(basename "$py")-venv" python3-venv
            "$py" -m venv "$venv"
        fi
    fi
    local stamp="$venv/.seam-installed"
    if [ ! -f "$stamp" ] || [ "$SEAM_ROOT/pyproject.toml" -nt "$stamp" ] || [ "$SEAM_ROOT/constraints.txt" -nt "$stamp" ]; then
        echo "seam: installing the project into $venv" >&2
        # the test, lint and type tools and the training framework (the `train` extra:
        # the learned in-betweening's tests train a few steps) at their pinned versions
        if ! { "$venv/bin/python" -m pip install -q --upgrade pip &&
               "$venv/bin/python" -m pip install -q -e "$SEAM_ROOT[test,train]" -c "$SEAM_ROOT/constraints.txt"; } \
               >"$venv/pip.log" 2>&1; then
            tail -n 30 "$venv/pip.log" >&2
            echo "seam: installing failed (full log: $venv/pip.log)" >&2
            return 1
        fi
        touch "$stamp"
    fi
    SEAM_PY="$venv/bin/python"
}
