//! `mpiexec -n N tetvr render|iso|info`: the same commands over the ranks of an MPI job (feature
//! `mpi`), each rank with its piece of the mesh. Only rank 0 prints and writes files. A failure on
//! any rank ends every rank with one line from rank 0 naming the rank and the problem (exit 2).

use super::render;
use tetvr::distributed::mpi::MpiComm;
use tetvr::distributed::{self, Comm, CommExt, LocalPiece};
use tetvr::progress::Quiet;

/// Run `command` on every rank, then end the job as one: where any rank failed, rank 0 prints the
/// failure and every rank exits 2 once it has (a rank that exits first can make `mpiexec` end the
/// others before rank 0's line is out).
pub fn as_one_job(comm: MpiComm, command: impl FnOnce(&MpiComm) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let outcome = command(&comm).map_err(|e| match e.downcast::<tetvr::Error>() {
        Ok(e) => e,
        Err(e) => tetvr::Error::Usage(format!("{e:#}")),
    });
    // Every rank reaches this exchange: a failure inside the collective steps was agreed there
    // (`CommExt::agree`), one of rank 0's own (writing the output) is shared here.
    let Err(e) = comm.agree(outcome) else { return Ok(()) };
    if comm.rank() == 0 {
        eprintln!("tetvr: error: {e}");
    }
    // Nobody leaves before rank 0 has said why.
    let _ = comm.all_gather(&[]);
    drop(comm);
    std::process::exit(2)
}

/// This rank's piece of the file the arguments name (or of the default scene).
fn piece(comm: &MpiComm, scene: &super::scene::SceneArgs, fields: &tetvr::FieldSelection) -> anyhow::Result<LocalPiece> {
    Ok(comm.agree(LocalPiece::read_or_default(comm, scene.file.as_deref(), fields, scene.steps.read_options()))?)
}

pub fn render(args: &render::Args, comm: MpiComm) -> anyhow::Result<()> {
    as_one_job(comm, |comm| {
        let scene_options = args.scene_options();
        let options = args.options();
        let lead = comm.rank() == 0;
        // Each rank opens its own: ranks sharing a node share its GPU.
        let chosen = comm.agree(tetvr::render::Backend::choose(options.backend, options.cpu_only()))?;
        if let Some(note) = chosen.note.as_deref().filter(|_| lead) {
            eprintln!("tetvr: {note} on rank 0");
        }
        let piece = piece(comm, &args.scene, &scene_options.fields_to_read())?;
        let ds = distributed::scene(comm, piece, &scene_options)?;
        if lead && ds.read_whole {
            eprintln!(
                "tetvr: note: each of the {} ranks read the whole file ({} tets) and kept its part; cut it once with `tetvr partition FILE --parts {} -o FILE.pvtu` and each rank reads only its own pieces",
                comm.size(),
                ds.tets,
                comm.size()
            );
        }
        let camera = ds.camera(&options)?;
        if let Some(frame) = distributed::render(comm, &ds, &options, &chosen.backend, &camera, &Quiet)? {
            render::save(args, frame)?;
        }
        Ok(())
    })
}
