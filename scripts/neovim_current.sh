#!/usr/bin/env bash
# Fetches the newest Neovim Debian has (unstable's, 0.11 or later) with the C library and shared
# libraries it was built against into FOLDER, without installing anything: Debian 12's own C
# library is older than that build needs, so FOLDER/nvim starts it through its own dynamic loader.
# Prints the wrapper's path. Exit 0 when it runs, 2 when it cannot be fetched.
# usage: scripts/neovim_current.sh FOLDER
set -euo pipefail
folder="${1:?usage: scripts/neovim_current.sh FOLDER}"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
mkdir -p "$folder/debs" "$folder/root"
cd "$folder"
if [ ! -x nvim ]; then
    curl -fsS -m 120 "$mirror/dists/sid/main/binary-amd64/Packages.xz" | xz -d > Packages ||
        { echo "neovim_current: cannot read $mirror/dists/sid" >&2; exit 2; }
    # Neovim, its runtime files, and every library its binary links (read from the package's
    # Depends would pull in far more than it loads; these are what `ld.so --list` asks for).
    for package in neovim neovim-runtime libc6 libgcc-s1 libluajit-5.1-2 libluajit-5.1-common \
        lua-lpeg lua-luv libunibilium4 libutf8proc3 libuv1t64 \
        "$(awk '/^Package: libtree-sitter0\.[0-9]+$/ {print $2}' Packages | sort -V | tail -n 1)"; do
        file="$(awk -v p="$package" '$0 == "Package: " p {f = 1} f && /^Filename:/ {print $2; exit}' Packages)"
        [ -n "$file" ] || { echo "neovim_current: $package is not in sid" >&2; exit 2; }
        curl -fsS -m 120 -o "debs/$(basename "$file")" "$mirror/$file" ||
            { echo "neovim_current: cannot fetch $file" >&2; exit 2; }
        dpkg-deb -x "debs/$(basename "$file")" root
    done
    lib="$PWD/root/usr/lib/x86_64-linux-gnu"
    cat > nvim <<WRAPPER
#!/bin/sh
VIMRUNTIME="$PWD/root/usr/share/nvim/runtime" exec "$lib/ld-linux-x86-64.so.2" --library-path "$lib" "$PWD/root/usr/bin/nvim" "\$@"
WRAPPER
    chmod +x nvim
fi
./nvim --version | head -n 1 | grep -q '^NVIM v0\.\(1[1-9]\|[2-9][0-9]\)' ||
    { echo "neovim_current: $(./nvim --version 2>&1 | head -n 1) is not 0.11 or later" >&2; exit 2; }
echo "$PWD/nvim"
