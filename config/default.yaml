# coseek defaults a user may tune. Every component takes an options struct whose in-class defaults
# are the values below; units are in the names.
