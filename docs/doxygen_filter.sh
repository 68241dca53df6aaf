#!/bin/sh
# Doxygen input filter: the fabric's "<n n>" (an average of n (x) n) is text, not an HTML tag.
exec sed -e 's/<n n>/\\<n n\\>/g' "$1"
