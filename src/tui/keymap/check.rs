//! What a keymap must satisfy once a user file is merged over the default: no key does two
//! things in one context (the first action would win without a word), and the explorer can
//! always be left (`quit` or `force_quit` has a key that no pane's own binding hides). Over
//! popups and while typing, Ctrl-C quits whatever the keymap says.

use super::{Action, Context, Key, Keymap};

/// A keymap that breaks a rule, with the actions involved (the first is where to point).
#[derive(Debug)]
pub struct KeymapProblem {
    pub actions: Vec<Action>,
    pub message: String,
}

pub fn check(map: &Keymap) -> Result<(), KeymapProblem> {
    for context in Context::ALL {
        check_clashes(map, context)?;
    }
    check_quit_reachable(map)
}

fn in_context(context: Context) -> impl Iterator<Item = Action> {
    Action::ALL
        .iter()
        .copied()
        .filter(move |a| a.context() == context)
}

fn check_clashes(map: &Keymap, context: Context) -> Result<(), KeymapProblem> {
    let mut seen: Vec<(Key, Action)> = Vec::new();
    for action in in_context(context) {
        for &key in map.keys(action) {
            if let Some(&(_, other)) = seen.iter().find(|(k, a)| *k == key && *a != action) {
                return Err(KeymapProblem {
                    actions: vec![action, other],
                    message: format!(
                        "`{key}` is bound to both `{}` and `{}` in [{}]; give one of them another key",
                        other.name(),
                        action.name(),
                        context.table()
                    ),
                });
            }
            seen.push((key, action));
        }
    }
    Ok(())
}

fn check_quit_reachable(map: &Keymap) -> Result<(), KeymapProblem> {
    let quitting = [Action::Quit, Action::ForceQuit];
    let quit_keys: Vec<Key> = quitting
        .iter()
        .flat_map(|&a| map.keys(a))
        .copied()
        .collect();
    if quit_keys.is_empty() {
        return Err(KeymapProblem {
            actions: quitting.to_vec(),
            message: "`quit` and `force_quit` have no key; give one of them a key, or the explorer cannot be left".into(),
        });
    }
    // The panes fall back to the global keys: a pane's own binding of a key hides it.
    let panes = Context::ALL.into_iter().filter(|c| {
        !matches!(
            c,
            Context::Global | Context::Popup | Context::Confirm | Context::Input
        )
    });
    for context in panes {
        let hidden_by = |key: &Key| in_context(context).find(|&a| map.keys(a).contains(key));
        if let Some(action) = quit_keys
            .iter()
            .map(hidden_by)
            .collect::<Option<Vec<_>>>()
            .and_then(|hiding| hiding.first().copied())
        {
            return Err(KeymapProblem {
                actions: vec![action, Action::Quit],
                message: format!(
                    "in [{}] every key of `quit` and `force_quit` is taken by the pane's own bindings (`{}` first), so the explorer cannot be left from there; keep one quitting key free",
                    context.table(),
                    action.name()
                ),
            });
        }
    }
    Ok(())
}
