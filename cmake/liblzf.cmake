# liblzf 3.6 (Debian liblzf-dev): the reference LZF decoder that `symscan-bench lzf` measures
# engine/io/lzf_decompress.cpp against (docs/stages/io.md, "LZF").
find_package(liblzf CONFIG REQUIRED)
