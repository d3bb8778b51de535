"""An independent check rig (issue 11): a renderer and session writer that share no code with
``handle_app.core.synth``, so processing is measured on sessions it was not tuned on."""
