#!/usr/bin/env bash
# Usage: tools/install.sh [--binary FILE] PREFIX
#
# Installs fluidrig as a ROS 2 package into PREFIX, laid out as ament does, so that
# with PREFIX on AMENT_PREFIX_PATH `ros2 launch fluidrig fluidrig.launch.py`,
# `ros2 run fluidrig fluidrig` and get_package_share_directory('fluidrig') find it:
#
#   PREFIX/lib/fluidrig/fluidrig                         the node (what `ros2 run` runs)
#   PREFIX/bin/fluidrig                                  link to it, for PATH
#   PREFIX/share/ament_index/resource_index/packages/fluidrig   the index's marker (empty)
#   PREFIX/share/fluidrig/package.xml
#   PREFIX/share/fluidrig/launch/fluidrig.launch.py
#   PREFIX/share/fluidrig/rviz/fluidrig.rviz
#   PREFIX/share/fluidrig/config/params/fluidrig.yaml    its `scene` made absolute
#   PREFIX/share/fluidrig/config/scenes/*.yaml
#   PREFIX/share/fluidrig/config/fastdds_large_messages.xml
#   PREFIX/share/fluidrig/urdf/...                       the scenes' URDFs and meshes
#   PREFIX/share/fluidrig/interfaces/simulation_interfaces/   its source, for colcon
#   PREFIX/share/fluidrig/local_setup.sh                 puts PREFIX on AMENT_PREFIX_PATH and PATH
#
# The binary: --binary FILE (or FLUIDRIG_BINARY=FILE) installs an already built one;
# otherwise this runs `cargo build --release -p fluidrig` first (CARGO_TARGET_DIR is
# honoured). Rerunning replaces what an earlier run installed (share/fluidrig and
# lib/fluidrig are laid anew); a share/fluidrig or lib/fluidrig that this script did
# not make is left alone and the install refused.
set -euo pipefail

die() { printf 'install.sh: error: %s\n' "$*" >&2; exit 1; }
usage() { sed -n '2,2s/^# //p' "${BASH_SOURCE[0]}" >&2; exit 2; }

BINARY=${FLUIDRIG_BINARY-}
PREFIX=
while [[ $# -gt 0 ]]; do
  case $1 in
    --binary) [[ $# -ge 2 ]] || usage; BINARY=$2; shift 2 ;;
    --binary=*) BINARY=${1#--binary=}; shift ;;
    -h|--help) usage ;;
    -*) die "unknown option $1" ;;
    *) [[ -z $PREFIX ]] || usage; PREFIX=$1; shift ;;
  esac
done
[[ -n $PREFIX ]] || usage

REPO=$(cd -- "$(dirname -- "$(realpath -- "${BASH_SOURCE[0]}")")/.." && pwd -P)
[[ -f $REPO/package.xml && -f $REPO/launch_scripts/fluidrig.launch.py ]] || die "$REPO is not fluidrig's source tree"

# The prefix goes into AMENT_PREFIX_PATH (':'-separated) and, quoted, into YAML and sh.
PREFIX=$(realpath -m -- "$PREFIX")
case $PREFIX in
  *:*|*\'*|*\"*|*\\*|*$'\n'*) die "PREFIX must not contain ':', quotes, backslashes or newlines: $PREFIX" ;;
esac
case $PREFIX in
  /|/bin|/boot|/dev|/etc|/home|/lib|/lib64|/proc|/root|/run|/sbin|/sys|/tmp|/usr|/var|"${HOME:-/root}")
    die "refusing PREFIX=$PREFIX (a system folder; use e.g. /opt/fluidrig or ~/fluidrig_install)" ;;
esac
case $PREFIX/ in
  "$REPO"/crates/*|"$REPO"/config/*|"$REPO"/launch_scripts/*|"$REPO"/urdf/*|"$REPO"/interfaces/*|"$REPO"/tests/*|"$REPO"/tools/*|"$REPO"/)
    die "refusing PREFIX=$PREFIX inside the source tree's own folders" ;;
esac
[[ ! -e $PREFIX || -d $PREFIX ]] || die "$PREFIX exists and is not a folder"

if [[ -z $BINARY ]]; then
  command -v cargo >/dev/null || die "no cargo: install Rust, or pass --binary FILE"
  printf 'install.sh: cargo build --release -p fluidrig\n' >&2
  (cd "$REPO" && cargo build --release -p fluidrig --bin fluidrig) || die "cargo build failed"
  BINARY=${CARGO_TARGET_DIR:-$REPO/target}/release/fluidrig
  [[ $BINARY == /* ]] || BINARY=$REPO/$BINARY
fi
[[ -f $BINARY && -x $BINARY ]] || die "no executable at $BINARY"
[[ $("$BINARY" --version 2>/dev/null) == "fluidrig "* ]] || die "$BINARY --version does not answer \"fluidrig VERSION\": not a fluidrig binary"

SHARE=$PREFIX/share/fluidrig
LIB=$PREFIX/lib/fluidrig
MARK=.fluidrig-install   # what says a folder is this script's to lay anew
for d in "$SHARE" "$LIB"; do
  if [[ -e $d && ! -e $d/$MARK ]]; then
    die "$d exists and was not made by tools/install.sh: remove it yourself, or pick another PREFIX"
  fi
done
BIN_LINK_TARGET=../lib/fluidrig/fluidrig
if [[ -e $PREFIX/bin/fluidrig || -L $PREFIX/bin/fluidrig ]] &&
  [[ $(readlink -- "$PREFIX/bin/fluidrig" 2>/dev/null) != "$BIN_LINK_TARGET" ]]; then
  die "$PREFIX/bin/fluidrig exists and is not this script's link to $BIN_LINK_TARGET: remove it yourself, or pick another PREFIX"
fi

# Lay the new tree out beside the old one and swap at the end: a copy that fails
# leaves the earlier install as it was.
mkdir -p -- "$PREFIX/share/ament_index/resource_index/packages" "$PREFIX/lib" "$PREFIX/bin"
NEW_SHARE=$(mktemp -d "$PREFIX/share/.fluidrig.new.XXXXXX")
NEW_LIB=$(mktemp -d "$PREFIX/lib/.fluidrig.new.XXXXXX")
trap 'rm -rf -- "$NEW_SHARE" "$NEW_LIB"' EXIT
chmod 755 "$NEW_SHARE" "$NEW_LIB"

install -m 755 -- "$BINARY" "$NEW_LIB/fluidrig"
install -m 644 -- "$REPO/package.xml" "$NEW_SHARE/package.xml"
install -D -m 644 -- "$REPO/launch_scripts/fluidrig.launch.py" "$NEW_SHARE/launch/fluidrig.launch.py"
install -D -m 644 -- "$REPO/launch_scripts/fluidrig.rviz" "$NEW_SHARE/rviz/fluidrig.rviz"
install -D -m 644 -- "$REPO/launch_scripts/fastdds_large_messages.xml" "$NEW_SHARE/config/fastdds_large_messages.xml"
mkdir -p -- "$NEW_SHARE/config/scenes" "$NEW_SHARE/config/params" "$NEW_SHARE/interfaces"
install -m 644 -- "$REPO"/config/scenes/*.yaml "$NEW_SHARE/config/scenes/"
cp -R -- "$REPO/urdf" "$NEW_SHARE/urdf"
cp -R -- "$REPO/interfaces/simulation_interfaces" "$NEW_SHARE/interfaces/simulation_interfaces"
find "$NEW_SHARE/urdf" "$NEW_SHARE/interfaces" -type d -exec chmod 755 {} + -o -type f -exec chmod 644 {} +

# The params file names its scene relative to the source tree; installed, it names
# the installed copy, so that `--params-file` works from any folder.
PARAMS_SRC=$REPO/config/params/fluidrig.yaml
grep -Eq '^    scene: config/scenes/[A-Za-z0-9_.-]+\.yaml' "$PARAMS_SRC" ||
  die "$PARAMS_SRC: no 'scene: config/scenes/NAME.yaml' line to point at the installed scenes"
SHARE_SED=$(printf '%s' "$SHARE" | sed 's/[&#\\]/\\&/g')
sed -E "s#^    scene: (config/scenes/[A-Za-z0-9_.-]+\.yaml)#    scene: '$SHARE_SED/\1'#" "$PARAMS_SRC" >"$NEW_SHARE/config/params/fluidrig.yaml"
chmod 644 "$NEW_SHARE/config/params/fluidrig.yaml"

cat >"$NEW_SHARE/local_setup.sh" <<EOF
# Generated by fluidrig's tools/install.sh: \`. $SHARE/local_setup.sh\` (sh, bash, zsh)
# puts this install on AMENT_PREFIX_PATH (ros2 launch/run, get_package_share_directory)
# and its bin/ on PATH.
case ":\${AMENT_PREFIX_PATH-}:" in
  *':$PREFIX:'*) ;;
  *) export AMENT_PREFIX_PATH='$PREFIX'\${AMENT_PREFIX_PATH:+":\$AMENT_PREFIX_PATH"} ;;
esac
case ":\${PATH-}:" in
  *':$PREFIX/bin:'*) ;;
  *) export PATH='$PREFIX/bin'\${PATH:+":\$PATH"} ;;
esac
EOF
chmod 644 "$NEW_SHARE/local_setup.sh"
printf 'installed by %s from %s\n' "tools/install.sh" "$REPO" >"$NEW_SHARE/$MARK"
printf 'installed by %s from %s\n' "tools/install.sh" "$REPO" >"$NEW_LIB/$MARK"

rm -rf -- "$SHARE" "$LIB"
mv -- "$NEW_SHARE" "$SHARE"
mv -- "$NEW_LIB" "$LIB"
trap - EXIT
: >"$PREFIX/share/ament_index/resource_index/packages/fluidrig"
ln -sfn -- "$BIN_LINK_TARGET" "$PREFIX/bin/fluidrig"

printf 'install.sh: installed fluidrig into %s\n' "$PREFIX" >&2
printf 'install.sh: use it with  . %s/local_setup.sh  (or AMENT_PREFIX_PATH=%s:$AMENT_PREFIX_PATH), then\n' "$SHARE" "$PREFIX" >&2
printf 'install.sh:   ros2 launch fluidrig fluidrig.launch.py\n' >&2
