//! libz3, opened the first time a query is asked, never at process start.
//!
//! Linking libz3 (and through it libstdc++) made every `clfcert` process pay for their
//! relocations and static constructors, about 2–2.5 ms on the reference machine, although
//! most runs never ask z3 anything (docs/benchmarks.md). The binary therefore does not link
//! libz3: [`solve`] opens it with the dynamic loader on first use and binds the thirty
//! functions of z3's C API that an SMT-LIB query needs (parse, check, model). The C API is
//! z3's stable interface; these functions have kept their signatures since 4.8.0.
//!
//! Soundness does not rest on this file: z3 only ever closes a box by answering `unsat`,
//! which [`solve`] reports only when `Z3_solver_check` returned `Z3_L_FALSE` for a script
//! that parsed without an error. A library that cannot be opened, a missing symbol, an
//! older z3 or a parse error is [`Answer::Unknown`] with the reason, so the box stays open.
//!
//! Which library: `$CLFCERT_LIBZ3` when set and not empty (a path or a file name; nothing
//! else is tried), else `libz3.so.4` then `libz3.so` (Debian's `libz3-4`/`libz3-dev`),
//! `libz3.dylib` on macOS.

use super::Answer;
use libloading::Library;
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::sync::OnceLock;

type Ptr = *mut c_void;

/// The oldest z3 whose C API matches the signatures below (`Z3_bool` is C `bool` from 4.8).
const OLDEST: (c_uint, c_uint) = (4, 8);

/// Declares the table of C functions and its loader: one field per function, each bound
/// from the symbol of the same name with a `Z3_` prefix.
macro_rules! api {
    ($($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// The bound functions of z3's C API (field `f` is `Z3_f`).
        #[allow(non_snake_case)]
        struct Api {
            $($name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            /// Keeps the functions above valid; never dropped (it lives in a static).
            _lib: Library,
        }

        impl Api {
            /// Binds every function of the table from `lib`.
            fn bind(lib: Library) -> Result<Api, String> {
                // SAFETY: each symbol is z3's C API function of that name, whose C
                // signature (z3_api.h, 4.8 and later) is the field's type.
                unsafe {
                    Ok(Api {
                        $($name: *lib
                            .get(concat!("Z3_", stringify!($name), "\0").as_bytes())
                            .map_err(|e| format!("libz3 has no Z3_{}: {e}", stringify!($name)))?,)*
                        _lib: lib,
                    })
                }
            }
        }
    };
}

api! {
    get_version: fn(*mut c_uint, *mut c_uint, *mut c_uint, *mut c_uint);
    mk_config: fn() -> Ptr;
    del_config: fn(Ptr);
    mk_context_rc: fn(Ptr) -> Ptr;
    del_context: fn(Ptr);
    set_error_handler: fn(Ptr, Option<unsafe extern "C" fn(Ptr, c_int)>);
    get_error_code: fn(Ptr) -> c_int;
    get_error_msg: fn(Ptr, c_int) -> *const c_char;
    mk_string_symbol: fn(Ptr, *const c_char) -> Ptr;
    mk_params: fn(Ptr) -> Ptr;
    params_inc_ref: fn(Ptr, Ptr);
    params_dec_ref: fn(Ptr, Ptr);
    params_set_uint: fn(Ptr, Ptr, Ptr, c_uint);
    mk_solver: fn(Ptr) -> Ptr;
    solver_inc_ref: fn(Ptr, Ptr);
    solver_dec_ref: fn(Ptr, Ptr);
    solver_set_params: fn(Ptr, Ptr, Ptr);
    solver_from_string: fn(Ptr, Ptr, *const c_char);
    solver_check: fn(Ptr, Ptr) -> c_int;
    solver_get_reason_unknown: fn(Ptr, Ptr) -> *const c_char;
    solver_get_model: fn(Ptr, Ptr) -> Ptr;
    model_inc_ref: fn(Ptr, Ptr);
    model_dec_ref: fn(Ptr, Ptr);
    model_eval: fn(Ptr, Ptr, Ptr, bool, *mut Ptr) -> bool;
    mk_real_sort: fn(Ptr) -> Ptr;
    sort_to_ast: fn(Ptr, Ptr) -> Ptr;
    mk_const: fn(Ptr, Ptr, Ptr) -> Ptr;
    inc_ref: fn(Ptr, Ptr);
    dec_ref: fn(Ptr, Ptr);
    get_numeral_decimal_string: fn(Ptr, Ptr, c_uint) -> *const c_char;
}

/// `Z3_L_FALSE`, `Z3_L_TRUE` (`Z3_L_UNDEF` is 0).
const L_FALSE: c_int = -1;
const L_TRUE: c_int = 1;

/// The library names tried in order.
fn candidates() -> Vec<std::ffi::OsString> {
    if let Some(path) = std::env::var_os("CLFCERT_LIBZ3").filter(|p| !p.is_empty()) {
        return vec![path];
    }
    let names: &[&str] = if cfg!(target_os = "macos") {
        &["libz3.dylib"]
    } else if cfg!(windows) {
        &["libz3.dll"]
    } else {
        &["libz3.so.4", "libz3.so"]
    };
    names.iter().map(Into::into).collect()
}

/// Opens and binds the first candidate that is a libz3 of 4.8 or later.
fn open() -> Result<Api, String> {
    let mut why = vec![];
    for name in candidates() {
        match open_one(&name) {
            Ok(api) => return Ok(api),
            Err(e) => why.push(e),
        }
    }
    let hint = if std::env::var_os("CLFCERT_LIBZ3").is_some_and(|p| !p.is_empty()) {
        "the library CLFCERT_LIBZ3 names"
    } else {
        "set CLFCERT_LIBZ3 to libz3's path"
    };
    Err(format!("z3 is not available ({hint}): {}", why.join("; ")))
}

fn open_one(name: &std::ffi::OsStr) -> Result<Api, String> {
    // SAFETY: libz3's initialisers are those every program linking it runs.
    let lib = unsafe { Library::new(name) }.map_err(|e| e.to_string())?;
    let api = Api::bind(lib)?;
    let v = version(&api);
    if (v[0], v[1]) < OLDEST {
        return Err(format!(
            "{}: libz3 {}.{}.{} is older than {}.{}",
            name.to_string_lossy(),
            v[0],
            v[1],
            v[2],
            OLDEST.0,
            OLDEST.1
        ));
    }
    Ok(api)
}

fn version(api: &Api) -> [c_uint; 4] {
    let mut v = [0; 4];
    let [a, b, c, d] = &mut v;
    // SAFETY: four valid out-pointers.
    unsafe { (api.get_version)(a, b, c, d) };
    v
}

/// The library, opened once per process.
fn api() -> Result<&'static Api, String> {
    static API: OnceLock<Result<Api, String>> = OnceLock::new();
    API.get_or_init(open).as_ref().map_err(Clone::clone)
}

/// The version of the libz3 that queries run on ("4.8.12"), or why none can be opened
/// (opening it if this is the first ask).
pub fn available() -> Result<String, String> {
    let v = version(api()?);
    Ok(format!("{}.{}.{}", v[0], v[1], v[2]))
}

/// One thread's z3 context (z3 contexts are not shared between threads).
struct Context {
    api: &'static Api,
    ctx: Ptr,
}

impl Context {
    fn new(api: &'static Api) -> Result<Context, String> {
        // SAFETY: a fresh configuration, consumed by the context and then freed; with no
        // error handler, errors set the context's code (read by `error`) instead of exiting.
        unsafe {
            let cfg = (api.mk_config)();
            if cfg.is_null() {
                return Err("Z3_mk_config failed".into());
            }
            let ctx = (api.mk_context_rc)(cfg);
            (api.del_config)(cfg);
            if ctx.is_null() {
                return Err("Z3_mk_context_rc failed".into());
            }
            (api.set_error_handler)(ctx, None);
            Ok(Context { api, ctx })
        }
    }

    /// z3's message for the last call's error, if it failed.
    fn error(&self) -> Option<String> {
        // SAFETY: a live context; the message is a static or context-owned C string.
        unsafe {
            let code = (self.api.get_error_code)(self.ctx);
            (code != 0).then(|| text((self.api.get_error_msg)(self.ctx, code)))
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context is this value's own and is not used after.
        unsafe { (self.api.del_context)(self.ctx) }
    }
}

/// A C string copied out (z3 reuses its buffers); empty for NULL.
fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: z3 returns NUL-terminated strings valid until its next call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

thread_local! {
    static CONTEXT: RefCell<Option<Context>> = const { RefCell::new(None) };
}

/// Runs `f` on this thread's context, made on first use.
fn with_context<T>(f: impl FnOnce(&Context) -> Result<T, String>) -> Result<T, String> {
    CONTEXT
        .try_with(|slot| {
            let mut slot = slot
                .try_borrow_mut()
                .map_err(|_| "z3 called re-entrantly")?;
            if slot.is_none() {
                *slot = Some(Context::new(api()?)?);
            }
            f(slot.as_ref().expect("made above"))
        })
        .unwrap_or_else(|_| Err("z3 called while this thread ends".into()))
}

/// Runs an SMT-LIB script with z3 (a fresh solver on this thread's context), `timeout_ms`
/// per query (at least 1 ms: z3 reads 0 as no limit). Everything but a clean `unsat` or a
/// model is [`Answer::Unknown`].
pub fn solve(script: &str, timeout_ms: u32) -> Answer {
    let Ok(script) = CString::new(script) else {
        return Answer::Unknown("the query contains a NUL byte".into());
    };
    with_context(|c| Solver::new(c)?.run(&script, timeout_ms.max(1)))
        .unwrap_or_else(Answer::Unknown)
}

/// A solver and its parameters, released on drop.
struct Solver<'c> {
    c: &'c Context,
    solver: Ptr,
    params: Ptr,
}

impl<'c> Solver<'c> {
    fn new(c: &'c Context) -> Result<Solver<'c>, String> {
        let (api, ctx) = (c.api, c.ctx);
        // SAFETY: a live context; both objects are reference counted and held until drop
        // (without its parameters, the solver is released at once).
        unsafe {
            let solver = (api.mk_solver)(ctx);
            if solver.is_null() || c.error().is_some() {
                return Err("z3 could not make a solver".into());
            }
            (api.solver_inc_ref)(ctx, solver);
            let params = (api.mk_params)(ctx);
            if params.is_null() || c.error().is_some() {
                (api.solver_dec_ref)(ctx, solver);
                return Err("z3 could not make a parameter set".into());
            }
            (api.params_inc_ref)(ctx, params);
            Ok(Solver { c, solver, params })
        }
    }

    fn run(&self, script: &CStr, timeout_ms: u32) -> Result<Answer, String> {
        let (api, ctx, s) = (self.c.api, self.c.ctx, self.solver);
        // SAFETY: live context, solver and parameters; `script` is NUL-terminated.
        let status = unsafe {
            let key = (api.mk_string_symbol)(ctx, c"timeout".as_ptr());
            (api.params_set_uint)(ctx, self.params, key, timeout_ms);
            (api.solver_set_params)(ctx, s, self.params);
            self.check("setting the time-out")?;
            (api.solver_from_string)(ctx, s, script.as_ptr());
            self.check("parsing the query")?;
            (api.solver_check)(ctx, s)
        };
        self.check("checking")?;
        Ok(match status {
            L_FALSE => Answer::Unsat,
            L_TRUE => self.model(),
            // SAFETY: live context and solver.
            _ => Answer::Unknown(
                Some(text(unsafe { (api.solver_get_reason_unknown)(ctx, s) }))
                    .filter(|r| !r.is_empty())
                    .unwrap_or_else(|| "unknown".into()),
            ),
        })
    }

    fn check(&self, step: &str) -> Result<(), String> {
        self.c
            .error()
            .map_or(Ok(()), |e| Err(format!("z3 error {step}: {e}")))
    }

    /// The model's values of `d` and `t`, rounded to binary64.
    fn model(&self) -> Answer {
        let (api, ctx) = (self.c.api, self.c.ctx);
        // SAFETY: live context and solver; the model is held while it is read.
        unsafe {
            let m = (api.solver_get_model)(ctx, self.solver);
            if m.is_null() || self.c.error().is_some() {
                return Answer::Unknown("no model".into());
            }
            (api.model_inc_ref)(ctx, m);
            let d = self.value(m, c"d");
            let t = self.value(m, c"t");
            (api.model_dec_ref)(ctx, m);
            Answer::Sat { d, t }
        }
    }

    /// The model's value of the real constant `name` (completed), NaN if z3 gives none.
    fn value(&self, m: Ptr, name: &CStr) -> f64 {
        let (api, ctx) = (self.c.api, self.c.ctx);
        // SAFETY: live context and model; every AST made here is held while used and
        // released before returning.
        unsafe {
            let sort = (api.mk_real_sort)(ctx);
            let sort_ast = (api.sort_to_ast)(ctx, sort);
            (api.inc_ref)(ctx, sort_ast);
            let sym = (api.mk_string_symbol)(ctx, name.as_ptr());
            let var = (api.mk_const)(ctx, sym, sort);
            (api.inc_ref)(ctx, var);
            let mut out: Ptr = std::ptr::null_mut();
            let x = if (api.model_eval)(ctx, m, var, true, &mut out) && !out.is_null() {
                (api.inc_ref)(ctx, out);
                // 17 decimal places (z3 marks a cut with '?'): the point is only a
                // candidate, re-checked with interval arithmetic by the caller.
                let s = text((api.get_numeral_decimal_string)(ctx, out, 17));
                (api.dec_ref)(ctx, out);
                s.trim_end_matches('?').parse().unwrap_or(f64::NAN)
            } else {
                f64::NAN
            };
            (api.dec_ref)(ctx, var);
            (api.dec_ref)(ctx, sort_ast);
            x
        }
    }
}

impl Drop for Solver<'_> {
    fn drop(&mut self) {
        let (api, ctx) = (self.c.api, self.c.ctx);
        // SAFETY: the solver and parameters are this value's own references.
        unsafe {
            (api.params_dec_ref)(ctx, self.params);
            (api.solver_dec_ref)(ctx, self.solver);
        }
    }
}
