//! The run's router rules (zenoh's access control, by user name): which
//! process may say what on which key, enforced where messages enter the
//! router, before any process reads them.
//!
//! Everyone logged in may subscribe, query and follow tokens on the run's
//! keys, and receive anything. Only the server puts step announcements,
//! views and events, answers state queries and holds the server's token;
//! only the compiler answers map queries; only robot `i`'s process puts on
//! `robot/i/intent/final`, `robot/i/intent/waiting` and on the zones, and holds `robot/i/alive`.
//! Anything else is denied (the default). Round-1 intents share the zone
//! keys among all robots, which a rule on keys cannot tell apart: their
//! seals ([`crate::seal`]) do. So the rules keep a robot's host from
//! reaching the server's and the other robots' keys at all (a flood there
//! stops at the router), and the seals check who speaks on every message.

use crate::credential::Identity;
use crate::keys::Keys;

/// A JSON string.
fn q(s: &str) -> String {
    format!("{s:?}")
}

fn list(items: impl IntoIterator<Item = String>) -> String {
    format!("[{}]", items.into_iter().collect::<Vec<_>>().join(", "))
}

/// One allow rule.
fn rule(id: &str, flows: &[&str], messages: &[&str], keys: &[String]) -> String {
    format!(
        r#"{{"id": {}, "permission": "allow", "flows": {}, "messages": {}, "key_exprs": {}}}"#,
        q(id),
        list(flows.iter().map(|f| q(f))),
        list(messages.iter().map(|m| q(m))),
        list(keys.iter().map(|k| q(k))),
    )
}

/// The `access_control` section of the router's configuration for run
/// `keys` of the processes `who`.
pub fn access_control(keys: &Keys, who: &[Identity]) -> String {
    let all = format!("trellis/{}/**", keys.run());
    let mut rules = vec![
        rule(
            "read",
            &["ingress", "egress"],
            &["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query", "query"],
            std::slice::from_ref(&all),
        ),
        rule("receive", &["egress"], &["put", "delete", "reply", "liveliness_token"], std::slice::from_ref(&all)),
    ];
    let mut subjects =
        vec![format!(r#"{{"id": "everyone", "usernames": {}}}"#, list(who.iter().map(|w| q(&w.zenoh_user()))))];
    let mut policies = vec![r#"{"rules": ["read", "receive"], "subjects": ["everyone"]}"#.to_string()];
    for &w in who {
        let (puts, answers, token): (Vec<String>, Vec<String>, Vec<String>) = match w {
            Identity::Server => {
                (vec![keys.step(), keys.events(), keys.view_all()], vec![keys.state()], vec![keys.server_alive()])
            }
            Identity::Compiler => (vec![], vec![keys.map()], vec![]),
            Identity::Robot(id) => {
                (vec![keys.final_intent(id), keys.waiting(id), keys.zone_intents()], vec![], vec![keys.alive(id)])
            }
            Identity::Watcher => continue,
        };
        let id = w.zenoh_user();
        let own: Vec<(String, String)> = [
            ("puts", &["put"][..], puts),
            ("answers", &["declare_queryable", "reply"][..], answers),
            ("token", &["liveliness_token"][..], token),
        ]
        .into_iter()
        .filter(|(_, _, keys)| !keys.is_empty())
        .map(|(what, messages, keys)| {
            let rule_id = format!("{id}-{what}");
            (q(&rule_id), rule(&rule_id, &["ingress"], messages, &keys))
        })
        .collect();
        let rule_ids: Vec<String> = own.iter().map(|(r, _)| r.clone()).collect();
        rules.extend(own.into_iter().map(|(_, r)| r));
        subjects.push(format!(r#"{{"id": {}, "usernames": [{}]}}"#, q(&id), q(&id)));
        policies.push(format!(r#"{{"rules": {}, "subjects": [{}]}}"#, list(rule_ids), q(&id)));
    }
    format!(
        r#"{{"enabled": true, "default_permission": "deny", "rules": {}, "subjects": {}, "policies": {}}}"#,
        list(rules),
        list(subjects),
        list(policies)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_process_gets_its_own_keys_only() {
        let keys = Keys::new("r").unwrap();
        let acl = access_control(&keys, &Identity::of_run([0, 1]));
        assert!(acl.contains(r#""robot-1-puts", "permission": "allow", "flows": ["ingress"], "messages": ["put"], "key_exprs": ["trellis/r/robot/1/intent/final", "trellis/r/robot/1/intent/waiting", "trellis/r/zone/*/*/*/intent"]"#), "{acl}");
        assert!(acl.contains(r#"{"rules": ["robot-0-puts", "robot-0-token"], "subjects": ["robot-0"]}"#), "{acl}");
        assert!(acl.contains(r#""server-puts", "permission": "allow", "flows": ["ingress"], "messages": ["put"], "key_exprs": ["trellis/r/step", "trellis/r/events", "trellis/r/robot/*/view"]"#), "{acl}");
        assert!(!acl.contains("watcher-"), "the watcher only reads: {acl}");
    }
}
