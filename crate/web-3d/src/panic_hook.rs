//! A panic hook that reports instead of dying silently: the message goes to `console.error` and
//! to `globalThis.sasavanPanic(message)` when the page defines it (the viewer shows it in its
//! error banner and disables the controls that would touch the broken module).

use wasm_bindgen::prelude::*;

#[wasm_bindgen]
extern "C" {
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    #[wasm_bindgen(js_namespace = console, js_name = error)]
    fn console_error(message: &str);
}

/// The text shown for a panic: its message and where it happened.
pub fn describe(info: &std::panic::PanicHookInfo<'_>) -> String {
    let payload = info.payload();
    let message = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into());
    match info.location() {
        Some(l) => format!("sasavan-web panicked at {}:{}: {message}", l.file(), l.line()),
        None => format!("sasavan-web panicked: {message}"),
    }
}

pub fn install() {
    #[cfg(target_arch = "wasm32")]
    std::panic::set_hook(Box::new(|info| {
        let text = describe(info);
        console_error(&text);
        let global = js_sys::global();
        if let Ok(f) = js_sys::Reflect::get(&global, &JsValue::from_str("sasavanPanic")) {
            if let Some(f) = f.dyn_ref::<js_sys::Function>() {
                let _ = f.call1(&JsValue::NULL, &JsValue::from_str(&text));
            }
        }
    }));
}

/// Panics on purpose, so the page and the tests can check that the hook reports it.
#[wasm_bindgen]
pub fn trigger_test_panic() {
    panic!("test panic requested by the page");
}
