#!/usr/bin/env bash
# Set-up and entry point on Debian 12 (run as root, or with sudo available). Idempotent: a second
# run reuses what is installed.
#
#   bash setup.sh workflow [snakemake args...]   install, then reproduce every study (snakemake --cores 2)
#   bash setup.sh tests    [pytest args...]      install, then run the test suite
#   bash setup.sh install                        install only
#   bash setup.sh cluster  [pytest args...]      also SLURM and its Snakemake plugin, then the SLURM tests
set -euo pipefail
cd "$(dirname "$(readlink -f "$0")")"

# chromium: the tests open the HTML report in a headless browser
APT_PACKAGES=(liggghts openmpi-bin coreutils python3-venv libegl1 libegl-mesa0 libgl1-mesa-dri libglx-mesa0 chromium)
# libpmix-dev: the libpmix.so that SLURM's PMIx plugin loads to wire an MPI job's ranks (srun --mpi=pmix)
[ "${1:-}" = cluster ] && APT_PACKAGES+=(slurm-wlm munge libpmix-dev)

install_system() {
    local missing=()
    for pkg in "${APT_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        echo "setup: installing Debian packages: ${missing[*]}"
        local sudo=""
        [ "$(id -u)" -eq 0 ] || sudo="sudo"
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    fi
}

install_python() {
    local python="${PYTHON:-python3}"
    if [ ! -x .venv/bin/python ]; then
        echo "setup: creating .venv with $($python --version)"
        "$python" -m venv .venv
    fi
    # Reinstall only when the project's dependencies changed since the last install.
    local stamp=.venv/.installed-pyproject
    if ! cmp -s pyproject.toml "$stamp"; then
        echo "setup: installing Python dependencies into .venv"
        .venv/bin/python -m pip install -q --upgrade pip
        .venv/bin/python -m pip install -q -e ".[test]"
        .venv/bin/python -c "import post, snakemake, pyvista, vtk, cv2, scipy, pandas, jinja2, jsonschema, yaml, matplotlib, pytest"
        cp pyproject.toml "$stamp"
    fi
}

install_system
install_python
if [ "${1:-}" = cluster ]; then
    .venv/bin/python -c "import snakemake_executor_plugin_slurm" 2>/dev/null \
        || .venv/bin/python -m pip install -q -e ".[test,cluster]"
fi
export PATH="$PWD/.venv/bin:$PATH"
export VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow

command="${1:-install}"
[ $# -gt 0 ] && shift
case "$command" in
    workflow) exec snakemake --cores 2 "$@" ;;
    tests) exec python -m pytest "$@" ;;
    cluster) exec python -m pytest -m slurm "$@" ;;
    install) echo "setup: done (.venv/bin/snakemake --cores 2 runs the workflow)" ;;
    *) echo "usage: bash setup.sh workflow|tests|cluster|install [args...]" >&2; exit 2 ;;
esac
