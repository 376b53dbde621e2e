"""The unit conversions the model uses, defined once: it computes in SI (m, N, Pa) for the
lattice and in N/mm^2 (MPa) for the silicone, while every interface speaks mm and kPa."""

#: metres per millimetre
MM = 1e-3
#: MPa per kPa (the silicone's stress unit is N/mm^2)
KPA_TO_MPA = 1e-3
