"""Batch processing: many sessions with the one pipeline, on a shared local pool or a
Dask cluster (:func:`~handle_app.core.batch.batch.run_batch`)."""
