//! The trajectory style the results' figures and the viewer's map share: the task's markers, the
//! shortest path, each agent slot's dark → light path colours (early → late) and each method's
//! colours and label. Plain data (no drawing), so the page gets it through `crate/web`
//! (`style_json`) and draws what the figures draw.

use crate::Method;

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// The start marker (the SA² paper's yellow).
pub const START: Rgb = [250, 204, 21];
/// The goal marker (red).
pub const GOAL: Rgb = [220, 38, 38];
/// The shortest path (green, so no agent slot is green).
pub const SHORTEST_PATH: Rgb = [34, 160, 70];

/// An agent's path colours: dark at its first step, light at its last.
pub type PathColours = (Rgb, Rgb);

/// The path colours of the viewer's agent slots, in order (slot `i` takes entry `i` modulo the
/// length). Slot 0 is the figures' single-agent path (Fig. 4 / 5), the paper's blue.
pub const AGENT_PATHS: [PathColours; 6] = [
    ([8, 48, 107], [150, 205, 250]),  // blue
    ([84, 39, 143], [203, 180, 228]), // purple
    ([127, 39, 4], [253, 174, 107]),  // brown-orange (not green: that is the shortest path)
    ([0, 90, 100], [150, 215, 225]),  // teal
    ([60, 60, 60], [200, 200, 200]),  // grey
    ([85, 75, 20], [215, 205, 140]),  // olive
];

/// The path colours of a person walking the task in the viewer (magenta, whatever the agents).
pub const YOU_PATH: PathColours = ([122, 1, 119], [247, 104, 161]);

/// A method's colours in the figures that compare methods (learning curves, overlays): solid,
/// then light for bands and late steps. AV-Nav, AV-WaN and their ablations are blue, SA² on either orange.
pub fn method_colours(method: Method) -> PathColours {
    method_colours_const(method)
}

/// [`method_colours`] in constant expressions.
pub const fn method_colours_const(method: Method) -> PathColours {
    match method {
        Method::Sa2AvNav | Method::Sa2AvWan => ([230, 85, 13], [245, 180, 140]),
        Method::AvNav
        | Method::AvNavClassifierOnly
        | Method::AvNavLocationOnly
        | Method::AvWan
        | Method::AvWanClassifierOnly
        | Method::AvWanLocationOnly => ([31, 119, 180], [150, 190, 225]),
    }
}

/// The whole style as JSON for the page: `{start, goal, shortest_path, agent_paths: [[dark,
/// light]…], you_path, methods: {name: {label, short_label, colours}}}`.
pub fn style_json() -> String {
    let methods: serde_json::Map<String, serde_json::Value> = Method::ALL
        .into_iter()
        .map(|m| {
            let v =
                serde_json::json!({"label": m.label(), "short_label": m.short_label(), "colours": method_colours(m)});
            (m.name().to_string(), v)
        })
        .collect();
    serde_json::json!({
        "start": START,
        "goal": GOAL,
        "shortest_path": SHORTEST_PATH,
        "agent_paths": AGENT_PATHS,
        "you_path": YOU_PATH,
        "methods": methods,
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_agent_path_is_the_shortest_paths_green_and_each_fades_dark_to_light() {
        let luma = |c: Rgb| 0.299 * f64::from(c[0]) + 0.587 * f64::from(c[1]) + 0.114 * f64::from(c[2]);
        for (dark, light) in AGENT_PATHS.iter().chain([&YOU_PATH]) {
            assert!(luma(*dark) + 60.0 < luma(*light), "{dark:?} → {light:?}");
            let green = |c: Rgb| {
                let [r, g, b] = c.map(i32::from);
                g > r + 40 && g > b + 40
            };
            assert!(!green(*dark) && !green(*light), "{dark:?} {light:?} looks like the shortest path");
        }
    }

    #[test]
    fn the_style_json_lists_every_method_with_its_label() {
        let v: serde_json::Value = serde_json::from_str(&style_json()).unwrap();
        assert_eq!(v["agent_paths"].as_array().unwrap().len(), AGENT_PATHS.len());
        assert_eq!(v["start"], serde_json::json!(START));
        for m in Method::ALL {
            assert_eq!(v["methods"][m.name()]["label"], m.label());
        }
    }
}
