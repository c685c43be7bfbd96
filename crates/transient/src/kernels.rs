//! Hot loops compiled twice: for the baseline x86-64 (SSE2) and for CPUs
//! with AVX2 and FMA, chosen once per process. Today these are the block
//! LU's factorisation and solve ([`crate::block`]), whose padded columns
//! (four rows for the in-plane unknowns, eight for all six components) run
//! on 256-bit registers with AVX2, on 128-bit ones in the baseline build.
//!
//! A binary built for the baseline runs on every x86-64 CPU and still takes
//! the wider path where the CPU has it. Both paths compute the same IEEE
//! operations in the same order (Rust never fuses a multiply and an add on
//! its own, and the kernels call no `f64::mul_add`), so their results agree
//! bit for bit. The variable `RODFLOW_KERNELS=baseline` forces the baseline
//! path, for that check and for measurements. A build for a given CPU
//! (`-C target-cpu=...`) compiles both paths for that CPU.

use std::sync::OnceLock;

/// The environment variable that chooses the kernels' path:
/// [`KERNEL_PATHS`].
pub const KERNELS_VAR: &str = "RODFLOW_KERNELS";

/// The values of [`KERNELS_VAR`]: `auto` (the default: AVX2 where the CPU
/// has it) and `baseline`.
pub const KERNEL_PATHS: [&str; 2] = ["auto", "baseline"];

/// [`KERNELS_VAR`] checked: unset or one of [`KERNEL_PATHS`], else a
/// message that names the variable, its value and the values it takes.
/// The kernels treat any other value as `auto`; a front end refuses it.
pub fn kernel_setting() -> Result<(), String> {
    baseline_requested().map(|_| ())
}

/// Whether [`KERNELS_VAR`] asks for the baseline path (`false` unset or
/// `auto`), or the message of [`kernel_setting`] for another value.
fn baseline_requested() -> Result<bool, String> {
    match std::env::var(KERNELS_VAR) {
        Err(_) => Ok(false),
        Ok(v) if KERNEL_PATHS.contains(&v.as_str()) => Ok(v == KERNEL_PATHS[1]),
        Ok(v) => Err(format!(
            "{KERNELS_VAR} = {v:?}: must be one of {}",
            KERNEL_PATHS.join(", ")
        )),
    }
}

/// The path the kernels take in this process: `"avx2"` or `"baseline"`.
pub fn kernel_path() -> &'static str {
    if avx2() {
        "avx2"
    } else {
        "baseline"
    }
}

/// Whether the AVX2 compilations may run: the CPU has AVX2 and FMA, and
/// [`KERNELS_VAR`] is not `baseline`. Decided once per process.
#[inline]
pub(crate) fn avx2() -> bool {
    static AVX2: OnceLock<bool> = OnceLock::new();
    *AVX2.get_or_init(|| !baseline_requested().unwrap_or(false) && detected())
}

/// Whether the CPU has AVX2 and FMA, whatever `RODFLOW_KERNELS` says.
#[cfg(target_arch = "x86_64")]
pub(crate) fn detected() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Whether the CPU has AVX2 and FMA: never off x86-64.
#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn detected() -> bool {
    false
}

/// Define the method `$name` to run `$kernel` (an `#[inline(always)]`
/// method with the same arguments), compiled with AVX2 and FMA where
/// [`avx2`] allows, else as built.
macro_rules! dispatch {
    ($(#[$meta:meta])* $vis:vis fn $name:ident / $wide:ident = $kernel:ident
        (&mut self $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?) => {
        $crate::kernels::dispatch!(@emit [mut] $(#[$meta])* $vis fn $name / $wide = $kernel
            ($($arg : $ty),*) $(-> $ret)?);
    };
    ($(#[$meta:meta])* $vis:vis fn $name:ident / $wide:ident = $kernel:ident
        (&self $(, $arg:ident : $ty:ty)* $(,)?) $(-> $ret:ty)?) => {
        $crate::kernels::dispatch!(@emit [] $(#[$meta])* $vis fn $name / $wide = $kernel
            ($($arg : $ty),*) $(-> $ret)?);
    };
    (@emit [$($mutability:tt)?] $(#[$meta:meta])* $vis:vis fn $name:ident / $wide:ident
        = $kernel:ident ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?) => {
        $(#[$meta])*
        $vis fn $name(&$($mutability)? self $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if $crate::kernels::avx2() {
                // SAFETY: the CPU has AVX2 and FMA (`kernels::avx2`).
                return unsafe { self.$wide($($arg),*) };
            }
            self.$kernel($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        fn $wide(&$($mutability)? self $(, $arg: $ty)*) $(-> $ret)? {
            self.$kernel($($arg),*)
        }
    };
}

pub(crate) use dispatch;
