#pragma once
// Physical constants, SI, in one place (LAMMPS' set_units idea).
namespace selfcharge::constants {
inline constexpr double pi = 3.14159265358979323846;
inline constexpr double ln10 = 2.30258509299404568402;
inline constexpr double g_m_s2 = 9.80665;           // standard gravity (paper kicks use g)
inline constexpr double epsilon0_F_m = 8.8541878128e-12;
inline constexpr double coulomb_k_Nm2_C2 = 8.9875517923e9;  // k_e = 1/(4 pi eps0)
inline constexpr double pC_to_C = 1e-12;
}  // namespace selfcharge::constants
