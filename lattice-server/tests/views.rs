//! A view carries only what a robot senses: nothing in its message depends
//! on the structure beyond its window, unless the run is the oracle.

use trellis_compiler::{compile, Ordering};
use trellis_core::Information;
use trellis_lattice_server::Authority;

/// A row x = 0..19 with robot 0 on top of x = 1, and (with `far`) one
/// voxel more at [19, 1, 0], which is to go to [20, 0, 0]: work far
/// outside the view.
fn scenario(far: bool) -> trellis_core::Scenario {
    let (extra, goes_to) = if far { (", [19, 1, 0]", ", [20, 0, 0]") } else { ("", "") };
    let cells: Vec<String> = (0..20).map(|x| format!("[{x}, 0, 0]")).collect();
    let src = format!(
        "name = \"row\"\nbounds = {{ min = [-2, -2, -2], max = [21, 3, 2] }}\n\
         [initial]\ncells = [{}{extra}]\n[target]\ncells = [{}{goes_to}]\n\
         [[robots]]\nid = 0\nfoot = [1, 0, 0]\nnormal = \"+z\"\n\
         [[robots]]\nid = 1\nfoot = [17, 0, 0]\nnormal = \"+z\"\n",
        cells.join(", "),
        cells.join(", ")
    );
    trellis_core::Scenario::from_toml(&src, "row").expect("the row")
}

/// The bytes of robot 0's message of step 1.
fn bytes_of_robot_0(far: bool, information: Information) -> Vec<u8> {
    let s = scenario(far);
    let map = compile(&s, Ordering::Safe);
    let mut auth = Authority::new(s, &map, Default::default(), 0, 2).inform(information, 4);
    let msgs = auth.views();
    assert_eq!(msgs[0].view.me.id, 0);
    bincode::serde::encode_to_vec(&msgs[0], bincode::config::standard()).expect("a message encodes")
}

#[test]
fn a_voxel_far_outside_the_view_leaves_the_view_message_byte_for_byte_as_it_was() {
    for information in [Information::Gossip, Information::Local] {
        assert_eq!(bytes_of_robot_0(false, information), bytes_of_robot_0(true, information), "{information}");
    }
    // The oracle's guidance does depend on it: the test can tell.
    assert_ne!(bytes_of_robot_0(false, Information::Oracle), bytes_of_robot_0(true, Information::Oracle));
}
